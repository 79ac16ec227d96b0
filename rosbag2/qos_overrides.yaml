# QoS for a native `ros2 bag record` of a crawler (docs/interfaces.md, "Recording with native
# rosbag2"): ros2 bag record --qos-profile-overrides-path <this file> ...
# The crawler's streams are offered transient local with up to 10 000 samples of history; a
# recorder that takes them transient local is sent that history at once, stamped with the
# time it arrives. Volatile here: the bag starts when the recording starts, as for any topic.
# Deep and reliable: a fast-mode burst must not overflow the recorder's queue.
/crawler/setpoints:
  history: keep_last
  depth: 10000
  reliability: reliable
  durability: volatile
/crawler/joint_states:
  history: keep_last
  depth: 10000
  reliability: reliable
  durability: volatile
/crawler/odom:
  history: keep_last
  depth: 10000
  reliability: reliable
  durability: volatile
/crawler/progress:
  history: keep_last
  depth: 1000
  reliability: reliable
  durability: volatile
# /crawler/gait and /crawler/config stay transient local (rosbag2 adapts to the offer), so a
# bag started late still holds the stroke and the parameters in force. /clock likewise:
/clock:
  history: keep_last
  depth: 10000
  reliability: reliable
  durability: volatile
