name: fault_camera_black
description: The front camera goes black for 5 s (a dead sensor or cable).
extends: ../driving_case1_smoke.yaml
faults:
  cameras:
    - {camera: 0, kind: black, from: 10, to: 15}
