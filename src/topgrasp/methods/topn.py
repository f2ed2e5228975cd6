"""`topn`: the paper's own future work, Eq. 6/7 generalised from the best positive to the n
best: a set's min(n, P)-th highest-scoring positive (P its positives) must beat its best
negative by the margin, with the same calibration terms and the same sampler (Sec. V-B) as
`ranking`, whose settings it shares; `topn.n` in the config. Evaluate it with precision@n."""

from topgrasp.methods import Method
from topgrasp.methods.cnn import KIND
from topgrasp.methods.ranking import eq7_fit

METHOD = Method(name="topn", label="Top-n", config=("cnn", "ranking", "topn"),
                fit=eq7_fit(lambda training: {"top_n": training["topn"]["n"]}), kind=KIND)
