# lt3d_tracker: see README, Architecture. (Filled in as the module lands.)
