"""Which experiment next: expected information gain of candidate experiments
(``spheroid design``); the observables go through :mod:`._observables`."""
