// The CSV field splitting shared by the measurement and excitation-plan readers
// (calibration.cc, excitation.cc): one way to read a line, so both files refuse the same
// inputs the same way.
//
// Contract: pure; no allocation beyond the returned strings.
#ifndef SOFTARM_LIBS_CALIB_CSV_FIELDS_H_
#define SOFTARM_LIBS_CALIB_CSV_FIELDS_H_

#include <string>
#include <string_view>
#include <vector>

namespace softarm::calib::internal {

// `s` without leading and trailing spaces, tabs and carriage returns.
std::string Trim(std::string_view s);
// The comma-separated fields of `line`, each trimmed (an empty line is one empty field).
std::vector<std::string> SplitFields(const std::string& line);

}  // namespace softarm::calib::internal

#endif  // SOFTARM_LIBS_CALIB_CSV_FIELDS_H_
