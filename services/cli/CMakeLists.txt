# Floor 7: the `softarm` CLI (launch, supervise, watch, pull, play, bench). Holds no
# training logic of its own: every command is a thin layer over the libraries.
# `softarm watch --prometheus`'s endpoint over the run monitor (services/train).
softarm_library(NAME cli_monitor SOURCES prometheus_exporter.cc
                DEPS softarm::train_monitor prometheus-cpp::pull)
# The trajectory CSV reader of `play`, apart so that tests/fuzz can fuzz it.
softarm_library(NAME cli_trajectory SOURCES trajectory_file.cc DEPS softarm::env softarm::util)
# Every command of `softarm` and the app that dispatches them: a library so that tests/cli
# can walk the command table itself (every command answers --help).
softarm_library(NAME cli_app
  SOURCES
    cli_app.cc
    arm_options.cc
    config_command.cc
    arm_commands.cc
    bench_env_command.cc
    bench_transport_command.cc
    bench_update_command.cc
    bench_peak_command.cc
    train_local_command.cc
    train_command.cc
    watch_command.cc
    pull_command.cc
    play_command.cc
    task_flags.cc
    drive_command.cc
    rig_command.cc
    rig_session.cc
    calibrate_rig.cc
    plot_eval_command.cc
    command_text.cc
    report_command.cc
    calibrate_command.cc
    export_command.cc
    security_command.cc
  DEPS softarm::arm softarm::env softarm::util softarm::agent softarm::transport softarm::plot
       softarm::plot_eval softarm::report softarm::calib softarm::export
       softarm::service_common softarm::security softarm::train_app
       softarm::cli_trajectory softarm::policy
       # `softarm bench transport` only; the services never link it.
       softarm::transport_testing
       # `softarm bench update` and `bench peak` (measurement code outside the production
       # libraries).
       softarm::rl_bench softarm::nn_bench softarm::cli_monitor)
add_executable(softarm main.cc)
target_link_libraries(softarm PRIVATE softarm::cli_app)
softarm_target_settings(softarm)
