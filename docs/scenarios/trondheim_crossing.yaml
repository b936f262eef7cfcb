# A crossing in geographic coordinates (docs/scenarios.md, "Geographic
# coordinates"): the datum in the Trondheimsfjord, the own ship northbound
# along its meridian, a ferry from starboard heading west; the positions are
# latitudes/longitudes, the frame stays local NED about the datum.
name: trondheim_crossing
description: >-
  A ferry crosses from starboard; the encounter given in latitude/longitude
  about a datum in the Trondheimsfjord.
origin: {lat: 63.4400, lon: 10.4000}        # the datum, WGS 84
parameters:
  ferry_lon:
    unit: deg
    range: [10.415, 10.425]
    default: 10.42
    description: the ferry's start longitude (about 50 m per 0.001 deg here)
duration: 300
ownship:
  lat: 63.4400                               # = north 0, east 0
  lon: 10.4000
  course: 0
  speed: 5
  route:
    waypoints: [{lat: 63.4400, lon: 10.4000}, {lat: 63.4580, lon: 10.4000}]   # 2 km north
targets:
  - id: ferry
    length: 60
    beam: 12
    initial: {type: absolute, lat: 63.4490, lon: ferry_lon, course: 270, speed: 5}
