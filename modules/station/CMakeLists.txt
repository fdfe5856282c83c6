# station: the ground control station's web server (cpp-httplib), live state over Server-Sent
# Events, playback control, the page's JSON documents (docs/station-protocol.md). The page itself
# is web/, copied with its vendor files (three.js, uPlot from npm) by the aeroptam_web target.
aeroptam_module(station
  PUBLIC_DEPS aeroptam::system aeroptam::perception aeroptam::tracking aeroptam::map nlohmann_json::nlohmann_json aeroptam_opencv
  PRIVATE_DEPS PkgConfig::HTTPLIB fmt::fmt Threads::Threads
  TEST_DEPS PkgConfig::HTTPLIB)
