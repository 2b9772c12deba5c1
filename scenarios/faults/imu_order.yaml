name: fault_imu_order
description: Every IMU sample sent twice for 1 s, then neighbouring samples swapped for 1 s.
extends: ../driving_case1_smoke.yaml
faults:
  imu:
    - {kind: duplicate, from: 5, to: 6}
    - {kind: out_of_order, from: 7, to: 8}
