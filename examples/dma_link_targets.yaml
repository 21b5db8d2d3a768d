# Measured resonances of the DMA - Sapienza flexible link (lecture seed 002, "Frequency
# identification: single flexible link": "matching (within 1%) of resonances at
# f1 = 14.4, f2 = 34.2, and f3 = 69.3 Hz"). Joint torque-free: the frequency sweep's
# resonances of the link on its hub (the pinned-hub model of the lecture, "Dynamic
# modeling: single flexible link"). Tolerance: the lecture's 1 %.
- name: dma
  pose: [0.0]
  loop: free
  tolerance: 0.01
  frequencies_hz: [14.4, 34.2, 69.3]
