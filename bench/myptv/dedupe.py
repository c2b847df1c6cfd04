# remove duplicate matches (same frame + same blob triplet) left by forward+backward marching
import numpy as np, sys
P = np.loadtxt(sys.argv[1]); key = np.hstack([P[:, 3:6], P[:, -1:]])
_, idx = np.unique(key, axis=0, return_index=True); Q = P[np.sort(idx)]
print('rows', len(P), '->', len(Q))
np.savetxt(sys.argv[2], Q, fmt=['%.3f']*3 + ['%d']*3 + ['%.3f', '%.3f'], delimiter='\t')
