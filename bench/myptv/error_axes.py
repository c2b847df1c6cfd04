# per-axis error of MyPTV reconstructions matched (<1 mm) to seen tracers, all frames
import numpy as np, h5py, sys
from scipy.spatial import cKDTree
P = np.loadtxt(sys.argv[1] if len(sys.argv)>1 else 'run/particles'); f = h5py.File('seq/truth.h5','r'); E = []
for k in sorted(x for x in f['frames'] if x.isdigit()):
    fr = f['frames/'+k]; tr = fr['tracer'][()]==1; pos = fr['position'][()][tr]*1000
    Q = P[P[:,-1]==int(k)][:, :3]
    d, j = cKDTree(pos).query(Q); E.append(Q[d<1.0]-pos[j[d<1.0]])
E = np.vstack(E); print('n', len(E), 'mean', E.mean(0).round(3), 'std', E.std(0).round(3), 'median |e|', np.median(np.linalg.norm(E,axis=1)).round(3))
