# One scan of the own ship's radar: its detections (targets and clutter, not told
# apart) in range and bearing, with the own ship's GNSS fix and gyro heading at
# the scan, which place them in NED.
# Frame: "ned" (x north, y east, angles clockwise from north, radians), SI units.

float64 time                # scan instant [s], simulation time
float64 own_north           # the own ship's GNSS position at the scan, north [m]
float64 own_east            # and east [m]
float64 own_heading         # its gyro heading at the scan [rad], clockwise from north
float64[] range             # range of each detection [m], >= 0
float64[] bearing           # bearing of each detection relative to own_heading [rad], clockwise
