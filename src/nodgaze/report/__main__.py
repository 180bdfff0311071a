import sys

if sys.argv[1:2] == ["results"]:
    from nodgaze.report.results import main as results_main
    from nodgaze.report.specs import TABLES

    sys.exit(results_main(sys.argv[2:], TABLES))

from nodgaze.report import main  # noqa: E402

sys.exit(main())
