from nodes.roles.truth_world.node import main

raise SystemExit(main())
