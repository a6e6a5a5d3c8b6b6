from nodes.roles.navigator.node import main

raise SystemExit(main())
