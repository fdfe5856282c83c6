// aeroptam: monocular visual SLAM and obstacle warnings for small indoor drones.
#include <cstdio>
#include <exception>

#include <glog/logging.h>

#include "commands.hpp"

int main(int argc, char** argv) {
  // Ceres logs through glog; its warnings (e.g. a failed Cholesky step it recovers from) are not
  // for the operator's terminal. Errors still show.
  FLAGS_minloglevel = google::GLOG_ERROR;
  CLI::App app{"AeroPTAM: monocular PTAM-based localisation, mapping and obstacle warnings for indoor drones"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "aeroptam 0.1.0");
  // A command-line mistake is one error line too, as every other bad input.
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return std::string("aeroptam: error: ") + aeroptam::app::one_line(e.what()) + " (see --help)\n";
  });
  aeroptam::app::Action action;
  aeroptam::app::register_eval(app, action);
  aeroptam::app::register_simulate(app, action);
  aeroptam::app::register_info(app, action);
  aeroptam::app::register_run(app, action);
  aeroptam::app::register_eval_obstacles(app, action);
  aeroptam::app::register_lee(app, action);
  aeroptam::app::register_eval_points(app, action);
  aeroptam::app::register_darken(app, action);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (!action) return 2;
  try {
    return action();
  } catch (const std::exception& e) {
    // Expected failures come back as values; an exception here is unexpected but must still end
    // with one line and a non-zero exit rather than a crash.
    std::fprintf(stderr, "aeroptam: error: %s\n", aeroptam::app::one_line(e.what()).c_str());
    return 1;
  }
}
