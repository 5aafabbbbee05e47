# Lockstep acknowledgement, published by every lockstep node on /gnc/ack.
# frame = -1 announces that the node is ready (its publishers are matched).
string node                 # fully qualified node name, e.g. /sc1/lidar
int64 frame                 # frame index acknowledged, -1 = ready
string[] topics             # topics this node publishes (excluding /gnc/ack)
uint64[] published_counts   # cumulative number of messages published on each topic so far
string status               # "ok", or a short diagnostic
