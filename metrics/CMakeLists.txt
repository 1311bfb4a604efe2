# lt3d_metrics: see README, Architecture. (Filled in as the module lands.)
