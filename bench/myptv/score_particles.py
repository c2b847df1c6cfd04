# score MyPTV matching output (run/particles) against seq/truth.h5
import numpy as np, h5py, sys
from scipy.spatial import cKDTree
fn = sys.argv[1] if len(sys.argv)>1 else 'run/particles'
P = np.loadtxt(fn)
f = h5py.File('seq/truth.h5','r')
rows = []
for k in sorted(x for x in f['frames'] if x.isdigit()):
    fi = int(k); fr = f['frames/'+k]
    tr = fr['tracer'][()]==1; pos = fr['position'][()]*1000
    seen = tr & (fr['visible'][()]==1).all(0) & (fr['visible_fraction'][()]>=0.5).all(0)
    Q = P[P[:,-1]==fi]
    if len(Q): Q = Q[np.unique(Q[:, 3:6], axis=0, return_index=True)[1]]   # drop duplicate (fwd/bwd) matches
    R = Q[:, :3]
    if len(R)==0: rows.append((fi, seen.sum(), 0, 0, 0, 0)); continue
    d, _ = cKDTree(R).query(pos[seen])
    dg, _ = cKDTree(pos[tr]).query(R)
    rows.append((fi, seen.sum(), len(R), (d<0.3).mean(), (d<1.0).mean(), (dg>1.5).mean()))
print('frame  n_true  n_rec  rec<0.3mm  rec<1mm  ghost>1.5mm')
for r in rows: print('%5d %7d %6d %9.3f %8.3f %11.3f'%r)
a = np.array(rows)[:, 1:]
print('mean  %7.1f %6.1f %9.3f %8.3f %11.3f'%tuple(a.mean(0)))
