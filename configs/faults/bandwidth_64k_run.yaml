name: bandwidth_64k_run
description: every agent capped at 64 kbit/s (tc tbf) for the whole run (steps/s and latency under the cap)
events:
  - {at: 0, action: bandwidth, rate_kbit: 64, agents: all}
