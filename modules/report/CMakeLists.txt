# report: the self-contained report.html written after every run (ground station issue): summary,
# trajectory views, obstacle distance and warnings over time, FAST corners per level, tracking
# status timeline, timing histogram. Plots are inline SVG: the file needs no network and no script.
aeroptam_module(report
  PUBLIC_DEPS aeroptam::core
  PRIVATE_DEPS aeroptam::io fmt::fmt)
