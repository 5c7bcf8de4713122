"""The ensemble's progress bar: drawn on stderr while it runs and cleared at
the end (transient), so that stdout, which carries results, is untouched and
a log keeps no stale bar. The pty tests in test_cli.py see it drawn live."""

import gaitmodes as gm


def test_the_ensemble_bar_leaves_nothing_behind(capsys):
    seen = []
    ens = gm.ensemble("horse", 1.5, n=600, t_end=200, progress=True)
    out, err = capsys.readouterr()
    assert out == "" and err.strip() == "", err
    gm.ensemble("horse", 1.5, n=600, t_end=200, progress=lambda d, t: seen.append((d, t)))
    assert seen[-1] == (600, 600) and len(ens) == 600
