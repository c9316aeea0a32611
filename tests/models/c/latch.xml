<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="latch"
  guid="{a7c3e5f1-2b4d-4c6e-8a0b-1c3e5a7c9e10}"
  description="A discrete feedthrough yd = ud beside a discrete state that counts ud's changes (a test FMU)"
  generationTool="phri-cosim tests/models/c"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">

  <ModelExchange
    modelIdentifier="latch"
    needsExecutionTool="false"
    completedIntegratorStepNotNeeded="true"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false"/>

  <UnitDefinitions>
    <Unit name="1"/>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Events (none logged)"/>
    <Category name="logStatusError" description="Calls that fail (always logged)"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>

  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="x" valueReference="0" description="The integral of ud"
                    causality="local" variability="continuous" initial="exact">
      <Real start="0" unit="1"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="der(x)" valueReference="1" description="ud"
                    causality="local" variability="continuous" initial="calculated">
      <Real derivative="1" unit="1"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="ud" valueReference="2" description="A discrete input (refused in Continuous-Time Mode)"
                    causality="input" variability="discrete">
      <Real start="0" unit="1"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="yd" valueReference="3" description="ud: a direct feedthrough"
                    causality="output" variability="discrete" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="changes" valueReference="4" description="Event instants that found ud changed"
                    causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies="3" dependenciesKind="dependent"/>
      <Unknown index="5" dependencies="3" dependenciesKind="discrete"/>
    </Outputs>
    <Derivatives>
      <Unknown index="2" dependencies="3" dependenciesKind="dependent"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="2" dependencies="3"/>
      <Unknown index="4" dependencies="3"/>
      <Unknown index="5" dependencies="3"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
