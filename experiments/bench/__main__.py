from experiments.bench.run import main

raise SystemExit(main())
