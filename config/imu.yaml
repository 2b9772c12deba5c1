# IMU of the Xsens MTi-100 class, Kalibr imu.yaml format (continuous-time densities).
# Gyro white noise 0.01 deg/s/sqrt(Hz) = 1.745e-4 rad/s/sqrt(Hz);
# accelerometer white noise 60 ug/sqrt(Hz) = 5.886e-4 m/s^2/sqrt(Hz).
accelerometer_noise_density: 5.886e-4   # [m/s^2/sqrt(Hz)]
accelerometer_random_walk: 1.0e-4       # [m/s^3/sqrt(Hz)]
gyroscope_noise_density: 1.745e-4       # [rad/s/sqrt(Hz)]
gyroscope_random_walk: 4.0e-6           # [rad/s^2/sqrt(Hz)]
update_rate: 200.0                      # [Hz]
rostopic: /imu0
