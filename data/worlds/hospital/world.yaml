# The AWS RoboMaker hospital (data/maps/SOURCES.md) with a network of ten
# wall cameras along the corridors the demo path drives (demo_path.txt).
# Format: frontends/io/world_file.h. Coordinates in the map frame, metres.
#
# Layout: a lobby (y 4..12) with the reception desk, an entrance hall and a
# top cross corridor (y 17..19.4); two long corridors, west (x -6.4..-3.6) and
# east (x 3.6..6.4), joined by cross corridors at y -9 and y -14.5 and below
# the central blocks; a bottom hall (y -35..-32) and an open area (y -29..-26).
# Each camera hangs on a corridor wall 2.4-2.8 m up and looks along the
# corridor at a point about 1 m above the floor 3.5 m ahead, so the robot's
# tag mast (0.6 m) crosses the middle of the image at 2-5 m.
name: hospital
map: ../../maps/hospital/hospital_trinary.yaml   # free_thresh 0.196: grey stays unknown
robot:
  start: [0.0, 9.5, 180]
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
  # West corridor, top: on the west wall, looking south from the lobby end.
  - {id: cam01, position: [-6.35, 2.5, 2.6], look_at: [-5.0, -1.0, 1.0]}
  # West corridor, middle: on the central block, looking north.
  - {id: cam02, position: [-3.7, -6.5, 2.6], look_at: [-5.0, -3.0, 1.0]}
  # West corridor, below the y -9 cross corridor: west wall, looking south.
  - {id: cam03, position: [-6.35, -11.0, 2.5], look_at: [-5.0, -14.5, 1.0]}
  # West corridor, bottom: east wall, looking north up the corridor.
  - {id: cam04, position: [-3.7, -31.0, 2.5], look_at: [-5.0, -27.5, 1.0]}
  # Bottom hall, east end: looking west along the hall (a higher-resolution
  # camera with explicit intrinsics).
  - id: cam05
    position: [12.25, -33.0, 2.8]
    look_at: [8.7, -33.5, 1.0]
    resolution: [800, 600]
    intrinsics: [571.26, 571.26, 399.5, 299.5]
  # Open area above the bottom hall: corner of the west corridor, looking east.
  - {id: cam06, position: [-3.25, -26.25, 2.6], look_at: [0.25, -27.7, 1.0]}
  # East corridor, lower: on the central block, looking south.
  - {id: cam07, position: [3.7, -17.0, 2.6], look_at: [5.0, -20.5, 1.0]}
  # East corridor, top: east wall, looking south from the lobby end.
  - {id: cam08, position: [6.3, 2.5, 2.6], look_at: [5.0, -1.0, 1.0]}
  # Entrance hall: east wall, a wide-angle camera looking over the lobby.
  - {id: cam09, position: [5.75, 13.5, 2.8], look_at: [2.5, 10.5, 1.0], hfov_deg: 90,
     distortion: [-0.15, 0.03, 0, 0, 0]}
  # Top cross corridor, west end: looking east along it.
  - {id: cam10, position: [-12.3, 18.3, 2.5], look_at: [-8.8, 18.2, 1.0]}
