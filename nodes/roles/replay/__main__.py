from nodes.roles.replay.node import main

raise SystemExit(main())
