name: partition_agent2_10s
description: agent 2 cut off from everyone for 10 s from 3 s, then healed; it asks to be admitted again
events:
  - {at: 3, action: partition, agents: [2], duration: 10}
