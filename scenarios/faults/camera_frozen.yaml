name: fault_camera_frozen
description: The rear camera repeats its last frame for 5 s (a hung driver).
extends: ../driving_case1_smoke.yaml
faults:
  cameras:
    - {camera: 1, kind: frozen, from: 10, to: 15}
