name: loss_link_1to2
description: 50 % loss on the link from agent 1 to agent 2 only, from 2 s for 10 s
events:
  - {at: 2, action: loss, percent: 50, agents: [1], to: [2], duration: 10}
