"""Theory: Lemma 1's certificate, its design search and falsification, the safety envelope."""
