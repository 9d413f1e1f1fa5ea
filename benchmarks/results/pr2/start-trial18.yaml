# pr2 start of trial 18 of the protocol (rng([0, 18]) of the start-mode sampler), for the
# pictures in docs/img/pr2-seed1-trial18-*.png (docs/results.md, session 9)
mode: {door: closed, lever: closed, valve: closed}
q:
  pr2/base_x: -0.174534137969921
  pr2/base_y: 1.0128069588926365
  pr2/base_yaw: 2.8263742768064986
  pr2/torso_lift_joint: 0.0257539385552852
  pr2/head_pan_joint: -0.514223076314074
  pr2/head_tilt_joint: 1.2618755478429275
  pr2/l_shoulder_pan_joint: 0.5503857330142117
  pr2/l_shoulder_lift_joint: 1.0693408881783308
  pr2/l_upper_arm_roll_joint: 3.6338309802631077
  pr2/l_elbow_flex_joint: -0.19172897185335547
  pr2/l_forearm_roll_joint: 1.155057940484066
  pr2/l_wrist_flex_joint: -0.5197711478187721
  pr2/l_wrist_roll_joint: 3.003360232195468
  pr2/r_shoulder_pan_joint: -0.0314655231741221
  pr2/r_shoulder_lift_joint: 1.3863792033228233
  pr2/r_upper_arm_roll_joint: 0.0966744914701172
  pr2/r_elbow_flex_joint: -1.7350621569887854
  pr2/r_forearm_roll_joint: 1.2587301050995459
  pr2/r_wrist_flex_joint: -1.658850501082951
  pr2/r_wrist_roll_joint: -0.9514481000097685
  door: 0.0
  lever: -0.6
  valve: 0.0
