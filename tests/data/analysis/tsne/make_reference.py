#!/usr/bin/python3
# The reference numbers of tests/analysis/embedding_test.cpp: a data set of 300 points in 10
# dimensions around 4 well-separated centres, scikit-learn's exact t-SNE of it under five seeds
# (the same options as natlab's defaults), their trustworthiness (k = 5), and the trustworthiness
# of its 2-component PCA. Run from the repository root:
#   /usr/bin/python3 tests/data/analysis/tsne/make_reference.py
# It writes blobs.csv, sklearn_map.csv (the seed-0 map) and reference.json beside itself.
import json
import os
import sys

import numpy as np
import sklearn
from sklearn.datasets import make_blobs
from sklearn.decomposition import PCA
from sklearn.manifold import TSNE, trustworthiness

here = os.path.dirname(os.path.abspath(__file__))
x, labels = make_blobs(n_samples=300, n_features=10, centers=4, cluster_std=1.0,
                       center_box=(-10.0, 10.0), random_state=0)
x = np.round(x, 6)  # what blobs.csv holds, so natlab reads exactly these numbers
with open(os.path.join(here, "blobs.csv"), "w") as f:
    f.write("label," + ",".join(f"x{c}" for c in range(x.shape[1])) + "\n")
    for l, row in zip(labels, x):
        f.write(str(int(l)) + "," + ",".join(f"{v:.6f}" for v in row) + "\n")

options = dict(n_components=2, perplexity=30.0, early_exaggeration=12.0, learning_rate=200.0,
               n_iter=1000, init="random", method="exact")
runs = []
for seed in range(5):
    y = TSNE(random_state=seed, **options).fit_transform(x)
    runs.append(float(trustworthiness(x, y, n_neighbors=5)))
    if seed == 0:
        np.savetxt(os.path.join(here, "sklearn_map.csv"), y, fmt="%.9g", delimiter=",")
        map_trust = runs[-1]
pca = PCA(n_components=2).fit_transform(x)
reference = {
    "command": "/usr/bin/python3 tests/data/analysis/tsne/make_reference.py",
    "python": sys.version.split()[0],
    "numpy": np.__version__,
    "sklearn": sklearn.__version__,
    "data": "make_blobs(n_samples=300, n_features=10, centers=4, cluster_std=1.0, "
            "center_box=(-10, 10), random_state=0), rounded to 6 decimals",
    "tsne_options": options,
    "tsne_seeds": list(range(5)),
    "tsne_trustworthiness": runs,
    "tsne_trustworthiness_mean": float(np.mean(runs)),
    # trustworthiness of sklearn_map.csv as sklearn computes it, for checking natlab's formula
    "sklearn_map_trustworthiness": map_trust,
    "pca_trustworthiness": float(trustworthiness(x, pca, n_neighbors=5)),
    "n_neighbors": 5,
}
with open(os.path.join(here, "reference.json"), "w") as f:
    json.dump(reference, f, indent=2)
    f.write("\n")
print(json.dumps(reference, indent=2))
