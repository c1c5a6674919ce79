# The Willow Garage office (data/maps/SOURCES.md), a real laser SLAM map at
# 0.1 m/px, with nine wall cameras along the corridors the demo path drives
# (demo_path.txt). Format: frontends/io/world_file.h; map frame, metres.
#
# The corridors are 1.1-2.1 m wide (the west one is the narrowest), so the
# cameras look along them rather than across: each hangs 2.5-2.6 m up on a
# corridor wall and looks at a point about 1 m above the floor 3.5 m ahead.
# The map has laser "rays" through windows into the outside and grey (128)
# pixels: both read as unknown with free_thresh 0.15.
name: willow
map: ../../maps/willow_garage/willow-full.yaml
robot:
  start: [32.0, 22.0, 90]
  radius: 0.25
laser:
  beams: 361
  fov_deg: 180
  max_range: 8.0
  range_noise: 0.01
  rate_hz: 5
  pose_on_robot: [0.1, 0, 0]
odometry:
  alphas: [0.03, 0.005, 0.03, 0.005]
target:
  family: tag36h11
  tags:                        # four faces of a mast at the robot centre
    - {id: 0, size: 0.2, position: [0.12, 0, 0.6], facing_deg: 0}
    - {id: 1, size: 0.2, position: [0, 0.12, 0.6], facing_deg: 90}
    - {id: 2, size: 0.2, position: [-0.12, 0, 0.6], facing_deg: 180}
    - {id: 3, size: 0.2, position: [0, -0.12, 0.6], facing_deg: -90}
detection:
  pixel_noise: 0.5
  max_view_angle_deg: 75
  rate_hz: 10
camera_defaults:
  resolution: [640, 480]
  hfov_deg: 70
  distortion: [-0.08, 0.01, 0, 0, 0]
  max_range: 8.0
cameras:
  # Central corridor, south part: east wall, looking south at the start.
  - {id: cam01, position: [32.6, 29.0, 2.6], look_at: [32.0, 25.5, 1.0]}
  # Central corridor, north part: east wall, looking south.
  - {id: cam02, position: [33.2, 41.0, 2.6], look_at: [32.0, 37.5, 1.0]}
  # Top corridor: north wall near the bend, looking east along it.
  - {id: cam03, position: [22.5, 51.6, 2.5], look_at: [26.0, 50.9, 1.0]}
  # North-west corridor: north wall, looking east.
  - {id: cam04, position: [10.0, 47.8, 2.5], look_at: [13.5, 46.8, 1.0]}
  # West corridor, upper part: east wall, looking north.
  - {id: cam05, position: [7.7, 37.5, 2.5], look_at: [7.3, 41.0, 1.0]}
  # West corridor, lower part: west wall, looking north.
  - {id: cam06, position: [7.4, 23.5, 2.5], look_at: [7.8, 27.0, 1.0]}
  # Middle corridor: west wall, looking south into the meeting area.
  - {id: cam07, position: [14.5, 44.5, 2.6], look_at: [15.5, 41.0, 1.0]}
  # South corridor of the lab block: north wall, looking west.
  - {id: cam08, position: [40.0, 20.6, 2.6], look_at: [36.5, 18.8, 1.0]}
  # East corridor of the lab block: east wall, looking south.
  - {id: cam09, position: [44.1, 33.0, 2.6], look_at: [43.7, 29.5, 1.0]}
