from nodes.roles.sim_clock.node import main

raise SystemExit(main())
