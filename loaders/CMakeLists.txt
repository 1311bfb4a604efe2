# lt3d_loaders: see README, Architecture. (Filled in as the module lands.)
