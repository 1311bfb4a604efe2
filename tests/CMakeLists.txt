# Integration tests of the lt3d binary.
