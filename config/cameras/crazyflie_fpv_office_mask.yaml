# Detection mask for the Crazyflie FPV camera as mounted in ../shared/data/crazyflie_fpv_office_147
# (that clip's notes ask for the propeller and motor it always sees, bottom left, to be masked):
#   aeroptam run ../shared/data/crazyflie_fpv_office_147 --out D --config config/cameras/crazyflie_fpv_office_mask.yaml
# Rectangles [x0, y0, x1, y1] in level-0 pixels (x0 <= x < x1): the motor and its guard, and the
# blade reaching right from it. No FAST corner there becomes a match or a map point on any level,
# and no initialiser trail starts there. The hallway clip's camera was mounted differently (no
# propeller in view): no mask there. Measured (README, session 15; tracker seeds 1-12): 114-127
# frames with a pose, 7 of 12 seeds >= 120 (defaults: 116-127, 11 of 12); ATE against the onboard
# EKF 0.30-0.66 m (defaults 0.26-0.49 m): no gain on this clip, whose propeller was static.
tracker:
  fast:
    mask: [[45, 240, 180, 480], [0, 232, 300, 258]]
