import sys, json
from mjx_digit import evaluation
pol=sys.argv[1]
def main():
    out={}
    for dyn in ['strength=0.9','strength=0.85','mass=1.1,strength=0.9','mass=1.15','strength=1.15']:
        for v in (0.0, 0.3):
            r=evaluation.run(pol,[evaluation.Scenario(dynamics=dyn, speed=v)],16,10.0,backend='mujoco',workers=2)
            s=r.summaries[0]; out[f'{dyn}@{v}']=(s['success_rate'], round(s['distance_m_mean'],2))
            print(dyn, v, out[f'{dyn}@{v}'], flush=True)
    
if __name__=='__main__':
    main()
