# The world (no DDS). Written by the plant work (issue 3).
