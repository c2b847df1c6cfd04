# convert chutelab RGB frames to gray tif, tracers bright: max(0, B-(R+G)/2)
import numpy as np, os
from PIL import Image
cams = ['upstream','middle','downstream']
for i,c in enumerate(cams):
    d = 'run/Images_cam%d'%(i+1); os.makedirs(d, exist_ok=True)
    fs = sorted(f for f in os.listdir('seq/'+c) if f.endswith('.png'))
    for f in fs:
        a = np.asarray(Image.open('seq/%s/%s'%(c,f)).convert('RGB')).astype(float)
        v = np.clip(a[...,2] - 0.5*(a[...,0]+a[...,1]), 0, None)
        if f == fs[0]: print(c, a.shape, 'max', v.max(), 'p99', np.percentile(v,99), 'p50', np.median(v))
        v = np.clip(v*1.4, 0, 255).astype(np.uint8)   # x1.4 gain (no saturation), 8-bit
        Image.fromarray(v).save('%s/%s.tif'%(d, f[6:12]))
