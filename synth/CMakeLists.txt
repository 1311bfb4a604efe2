# lt3d_synth: see README, Architecture. (Filled in as the module lands.)
