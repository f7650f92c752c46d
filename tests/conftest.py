"""The test suite's shared set-up. The tests are grouped in folders as the library is (agents,
envs, scalarizers, training, analysis, study, commands) plus the reproductions and the project's
own checks; pytest puts this folder on sys.path for this conftest, so that every test folder
imports the shared helpers (``cli_harness``, ``random_transitions``, ``repo_paths``) by name."""
