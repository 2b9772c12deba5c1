name: fault_camera_exposure
description: The front camera's exposure jumps 2.5x for 6 s (auto-exposure gone wrong).
extends: ../driving_case1_smoke.yaml
faults:
  cameras:
    - {camera: 0, kind: exposure, from: 12, to: 18, gain: 2.5}
