from gfxcore.cli import main

raise SystemExit(main())
