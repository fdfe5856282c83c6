# Camera-specific tracker settings for the Kinect v1 RGB camera (TUM RGB-D fr1/fr2 sequences):
#   aeroptam run ../shared/data/tum_fr1_xyz_37 --out D --config config/cameras/kinect_v1_rgb.yaml
# Its CMOS sensor has a rolling shutter: the rows of a 30 Hz frame are exposed one after the other.
# The readout time (first row to last) is not published; 0.03 s is 90 % of the 33.3 ms frame
# time (the rest taken as vertical blanking). Measured on tum_fr1_xyz_37 over 0.02-0.033 s:
# ATE 3.2-4.7 mm against 5.2 mm with the global-shutter model (README).
tracker:
  rolling_shutter_readout_s: 0.03
  # The readout is fixed here; without this file aeroptam run estimates it (TUM fr1: 11 ms).
  rolling_shutter_estimate: off
