name: fault_imu_saturation_nan
description: A 0.3 s shock saturates the IMU, later 50 ms of readings are NaN.
extends: ../driving_case1_smoke.yaml
faults:
  imu:
    - {kind: saturation, from: 9, to: 9.3}
    - {kind: nan, from: 14, to: 14.05}
