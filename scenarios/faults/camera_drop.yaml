name: fault_camera_drop
description: The left camera drops its frames for 2 s, then the whole rig drops 0.5 s.
extends: ../driving_case1_smoke.yaml
faults:
  cameras:
    - {camera: 2, kind: drop, from: 10, to: 12}
    - {camera: -1, kind: drop, from: 18, to: 18.5}
