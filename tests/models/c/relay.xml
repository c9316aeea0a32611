<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="relay"
  guid="{7d1e3a5c-2b4f-4c6e-8a0b-5e1a7c3e9d12}"
  description="A chattering relay with hysteresis: der(x) = r, r switching at +-eps (a test FMU)"
  generationTool="phri-cosim tests/fmus/c"
  variableNamingConvention="structured"
  numberOfEventIndicators="1">

  <ModelExchange
    modelIdentifier="relay"
    needsExecutionTool="false"
    completedIntegratorStepNotNeeded="true"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false"/>

  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Switches"/>
    <Category name="logStatusError" description="Calls that fail (always logged)"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="0.01" stepSize="0.001"/>

  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="x" valueReference="0" description="The relay's state"
                    causality="output" variability="continuous" initial="exact">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="der(x)" valueReference="1" description="Rate of change of x: r"
                    causality="local" variability="continuous" initial="calculated">
      <Real derivative="1" unit="m/s"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="eps" valueReference="2" description="Half the hysteresis band"
                    causality="parameter" variability="fixed" initial="exact">
      <Real start="2e-4" unit="m" min="0"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="r" valueReference="3" description="The relay: +1 or -1"
                    causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="switches" valueReference="4" description="Switches so far"
                    causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="2" dependencies=""/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="2" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
