wdefault: {position_sigma_mm: 1, orientation_sigma_deg: 1}
robust: {loss: huber, scale_sigmas: 10, sensors: [LFoot1, LFoot2]}
sensors:
  LFoot2: {position_sigma_mm: 5}
