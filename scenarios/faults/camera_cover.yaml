name: fault_camera_cover
description: Something covers the right camera's lens for 6 s.
extends: ../driving_case1_smoke.yaml
faults:
  cameras:
    - {camera: 3, kind: cover, from: 10, to: 16}
