# lt3d_data_manifest: see README, Architecture. (Filled in as the module lands.)
