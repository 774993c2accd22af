name: loss30_all
description: 30 % random loss of every UDP packet every namespace sends, for the whole run (reliable QoS repairs it)
events:
  - {at: 0, action: loss, percent: 30, agents: all}
