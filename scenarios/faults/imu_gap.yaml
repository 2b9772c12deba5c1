name: fault_imu_gap
description: 200 ms of IMU samples never arrive.
extends: ../driving_case1_smoke.yaml
faults:
  imu:
    - {kind: gap, from: 12.0, to: 12.2}
