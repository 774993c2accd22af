name: kill_restart_agent2
description: SIGKILL of agent 2 once it has completed step 100; restarted (--resume) once the others reach step 170
events:
  - {at_step: 100, action: kill, agent: 2}
  - {at_step: 170, action: restart, agent: 2}
