# Kinect-like depth sensor, 60 deg horizontal field of view, planar scan at
# robot.sensor_height. 128 rays fill the 512-bin egocircle's 60 deg sector
# (~85 bins) at ~1.5 rays per bin; the real sensor's 640 columns also work.
# No return within range_max reads range_max + 1.
fov_deg: 60.0
rays: 128
range_min: 0.05
range_max: 5.5
clip: 8.0
# compiled: the scan's rays cast in the sensor plane against the solids'
# footprints (the same prisms pybullet holds); pybullet: pybullet's batch ray
# test on the world mesh, about 10x slower. They agree except for rays that
# graze a corner within about 1 mm (pybullet's triangle-edge tolerance).
raycast: compiled
