<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="lag"
  guid="{c4e6f8a0-2b4d-4f6a-8c0e-1a61a61a61a6}"
  description="First-order lag der(x) = (u - x)/T, frozen while hold, output y = x*gain_mode (a test FMU)"
  generationTool="phri-cosim tests/fmus/c"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">

  <ModelExchange
    modelIdentifier="lag"
    needsExecutionTool="false"
    completedIntegratorStepNotNeeded="true"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false"/>

  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
    <Unit name="1"/>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Events (the lag has none of its own)"/>
    <Category name="logStatusError" description="Calls that fail (always logged)"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="3" stepSize="0.01"/>

  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="x" valueReference="0" description="State of the lag"
                    causality="local" variability="continuous" initial="exact">
      <Real start="0" unit="1"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="der(x)" valueReference="1" description="Rate of change of the state: (u - x)/T, 0 while hold"
                    causality="local" variability="continuous" initial="calculated">
      <Real derivative="1" unit="1/s"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="u" valueReference="2" description="Input the state follows"
                    causality="input" variability="continuous">
      <Real start="0" unit="1"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="T" valueReference="3" description="Time constant of the lag"
                    causality="parameter" variability="fixed" initial="exact">
      <Real start="0.1" unit="s" min="0"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="y" valueReference="4" description="Output: the state times gain_mode"
                    causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="gain_mode" valueReference="5" description="Integer gain applied to the state in y"
                    causality="input" variability="discrete">
      <Integer start="1"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="hold" valueReference="6" description="While true the state is frozen (der(x) = 0)"
                    causality="input" variability="discrete">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="strict_modes" valueReference="7" description="Whether the discrete inputs are refused in Continuous-Time Mode (FMI 2.0's rule)"
                    causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="2" dependencies="1 3"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="2" dependencies="1 3 4 7"/>
      <Unknown index="5" dependencies="1 6"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
