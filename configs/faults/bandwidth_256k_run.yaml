name: bandwidth_256k_run
description: every agent capped at 256 kbit/s (tc tbf) for the whole run (steps/s and latency under the cap)
events:
  - {at: 0, action: bandwidth, rate_kbit: 256, agents: all}
