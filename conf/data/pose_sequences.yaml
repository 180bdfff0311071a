# A folder of <name>.pose.csv + <name>.gestures.csv pairs (format: docs/conventions.md), optional manifest.csv (file,person).
root: null
