from nodes.roles.recorder.node import main

raise SystemExit(main())
