name: bandwidth_64k
description: every agent capped at 64 kbit/s (tc tbf) from 1 s for 5 s
events:
  - {at: 1, action: bandwidth, rate_kbit: 64, agents: all, duration: 5}
