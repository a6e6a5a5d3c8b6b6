from nodes.roles.geons.node import main

raise SystemExit(main())
