import sys

if sys.argv[1:2] == ["results"]:
    from nodgaze.report.results import main as results_main

    sys.exit(results_main(sys.argv[2:]))

from nodgaze.report import main  # noqa: E402

sys.exit(main())
