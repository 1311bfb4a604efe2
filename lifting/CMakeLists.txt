# lt3d_lifting: see README, Architecture. (Filled in as the module lands.)
