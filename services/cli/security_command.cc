// `softarm security init`: the DDS Security material of a deployment (libs/security/pki.h):
// a CA, one identity per role, signed governance and per-identity permissions, in one
// folder that `softarm train --security DIR` and the security.* keys point at.
#include <iostream>
#include <memory>

#include "libs/security/pki.h"
#include "services/cli/commands.h"

namespace softarm::cli {

void AddSecurityCommands(CLI::App& root, CommandTable& table) {
  CLI::App* security =
      AddSubcommand(root, "security", "DDS Security material (CA, identities, permissions)");
  security->require_subcommand(1);
  CLI::App* init = AddSubcommand(
      *security, "init", "make a CA, identities, signed governance and permissions",
      "Writes into DIR (new or empty): ca.pem and private/ca_key.pem (the CA: keep the key\n"
      "off the run hosts), governance.xml/.p7s, and for each identity (learner, evaluator,\n"
      "operator, worker-0..N-1) <identity>/cert.pem, key.pem, permissions.xml/.p7s.\n"
      "Only the learner may publish weights, only workers transitions, only the evaluator\n"
      "reports and policy replies; the operator (watch, pull, train's monitor) reads\n"
      "metrics and reports and requests policies. Every file is mode 0600.\n"
      "Exit 2 on bad flags or when DIR is not empty, 1 when a file cannot be written.");
  auto options = std::make_shared<security::InitOptions>();
  auto expired = std::make_shared<std::vector<std::string>>();
  init->add_option("--dir", options->dir, "folder to create")->required();
  init->add_option("--workers", options->workers, "worker identities worker-0..N-1")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  init->add_option("--run-id", options->run_pattern,
                   "run ids the permissions cover (pattern, * and ? wildcards)")
      ->capture_default_str();
  init->add_option("--days", options->days, "validity of identities and permissions")
      ->check(CLI::Range(1, 36500))
      ->capture_default_str();
  init->add_option("--ca-days", options->ca_days, "validity of the CA certificate")
      ->check(CLI::Range(1, 36500))
      ->capture_default_str();
  init->add_option("--expired", *expired,
                   "identities to make already expired (for tests), comma-separated")
      ->delimiter(',');
  table.Bind(init, [options, expired] {
    security::InitOptions o = *options;
    o.expired = *expired;
    if (o.ca_days < o.days) o.ca_days = o.days;
    try {
      const security::InitResult r = security::InitSecurityDir(o);
      std::cout << "dir=" << o.dir << "\nidentities=";
      for (std::size_t i = 0; i < r.identities.size(); ++i) {
        std::cout << (i ? "," : "") << r.identities[i];
      }
      std::cout << "\nfiles=" << r.files.size() << "\n";
      return kExitOk;
    } catch (const std::invalid_argument& e) {
      std::cerr << "softarm security init: " << e.what() << "\n";
      return kExitUsage;
    } catch (const security::SecurityInitError& e) {
      std::cerr << "softarm security init: " << e.what() << "\n";
      return kExitFailure;
    }
  });
}

}  // namespace softarm::cli
