# A plant of your own (docs/online.md): any class with the Plant protocol of nlgpc.plants.base,
# e.g. plant=user plant._target_=mymodule.MyPlant plant.u_bounds=[0,1] plant.setpoints=[1,2]
# (+plant.args.k=2 passes k=2 to its constructor). A folder of your own YAML files works too:
# hydra.searchpath=[file:///path/to/myconf] plant=myplant (myconf/plant/myplant.yaml).
defaults:
  - user_schema
  - _self_
name: user
