import sys, time, numpy as np, torch
from omegaconf import OmegaConf
from discor_platform.config.schema import FQIConfig, WEIGHTING_SCHEMAS
from discor_platform.tabular.tree import tree
from discor_platform.agents.fqi import FQI
from discor_platform.sources.exact import ExactTable
from discor_platform.weighting.exact import make_exact_weighting
from discor_platform.evaluation.tabular import TabularEvaluator
torch.set_num_threads(1)
depth=int(sys.argv[1]); code=int(sys.argv[2]); hidden=eval(sys.argv[3]); alpha=float(sys.argv[4])
mdp=tree(depth, code)
for wname in ("onpolicy","uniform","discor","discor_oracle"):
    res=[]
    for seed in range(int(sys.argv[5])):
        torch.manual_seed(seed)
        cfg=OmegaConf.structured(FQIConfig); cfg.hidden_sizes=hidden; cfg.soft_temperature=alpha
        ag=FQI(cfg,None,torch.device("cpu"),mdp)
        w=make_exact_weighting(OmegaConf.structured(WEIGHTING_SCHEMAS[wname]),ag,mdp,"cpu")
        tab=ExactTable(mdp); idx=np.arange(len(tab)); b=tab.get(idx,"cpu")
        ev=TabularEvaluator(mdp,"t",0.95,alpha,True)
        hit=None; t0=time.time()
        for k in range(1,int(sys.argv[6])+1):
            info=ag.update(b,w.weights(idx,b,ag)); 
            if callable(info.get("weights",None)): pass
            w.observe(idx,b,info,ag)
            row=ev.evaluate(ag,k)[0]
            if row["normalized_return"]>=0.9:
                hit = hit or k
            else: hit=None
        res.append((hit, round(row["normalized_return"],3), round(time.time()-t0,1)))
    print(wname, res, flush=True)
