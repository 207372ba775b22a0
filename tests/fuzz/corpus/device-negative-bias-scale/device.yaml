name: my-device
description: A calibrated device.
accuracy: 0.1
sigma_bin_edges:
- 0.0
- 5.0
- 10.0
sigma:
- 0.03
- 0.05
bias_offset: 0.02
bias_scale: -2.0
source: fuzz
