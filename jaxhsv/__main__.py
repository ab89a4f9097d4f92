from jaxhsv.cli import main


raise SystemExit(main())
