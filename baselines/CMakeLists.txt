# lt3d_baselines: see README, Architecture. (Filled in as the module lands.)
