# lt3d_reports: see README, Architecture. (Filled in as the module lands.)
