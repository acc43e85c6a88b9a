# A BARN-like planar lidar (the Jackal's 270 deg scan, as in the BARN Challenge):
# 720 beams over 270 deg, 30 m range, at robot.sensor_height. The scan model is
# the depth sensor's (planar rays from the robot centre); no return within
# range_max reads range_max + 1.
fov_deg: 270.0
rays: 720
range_min: 0.1
range_max: 30.0
clip: 30.0
raycast: compiled
