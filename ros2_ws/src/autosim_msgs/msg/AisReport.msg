# One AIS position report as the own ship's receiver decoded it (fields quantised
# to the message's resolution: position 1/10000 arc-minute, SOG 0.1 kn, COG 0.1 deg).
# Frame: "ned" (x north, y east, angles clockwise from north, radians), SI units.
# Times are simulation time in seconds (AIS reports fall between samples).

uint32 mmsi                 # the transmitting station
float64 time                # time of the reported position [s]
float64 received            # when the report was received [s] (time + latency)
float64 north               # reported position north of the origin [m], NED x
float64 east                # reported position east of the origin [m], NED y
float64 sog                 # speed over ground [m/s]
float64 cog                 # course over ground [rad], clockwise from north, [0, 2 pi)
float64 length              # hull length from its static data [m]
float64 beam                # hull beam from its static data [m]
