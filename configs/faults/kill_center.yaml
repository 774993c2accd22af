name: kill_center
description: SIGKILL of the fusion center at step 500 (centralized); the agents go on by dead reckoning
events:
  - {at_step: 500, action: kill, target: center}
