from nodes.roles.gnc_averager.node import main

raise SystemExit(main())
